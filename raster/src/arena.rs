//! The draw triangles recorded since the last flush, which the tiles' bins index: slabs of
//! at most 2²⁰ set-up triangles, an index naming its slab in the high bits and the place
//! in it in the low ones. Each task of `draw_many` hands its chunk's triangles over as a
//! slab of their own, so they are not copied into one array for the frame (that copy ran
//! on one thread, a serial step of every parallel frame); single draws fill a slab of
//! their own while it has room.

use crate::draw_call::Shading;
use crate::rasterizer::QUERY_BIT;
use crate::setup::ScreenTri;

/// Bits of an index for the place in its slab.
const PLACE_BITS: u32 = 20;

/// The most triangles a slab holds.
pub(crate) const SLAB_LEN: usize = 1 << PLACE_BITS;

/// The most slabs between two flushes: their indices stay below [`QUERY_BIT`].
pub(crate) const MAX_SLABS: usize = (QUERY_BIT >> PLACE_BITS) as usize;

/// Set-up triangles and, for G-buffer draws, their shading (else empty).
#[derive(Default)]
pub(crate) struct Slab {
    pub tris: Vec<ScreenTri>,
    pub shading: Vec<Shading>,
}

impl Slab {
    /// The triangle at `index`.
    #[inline(always)]
    pub fn tri(slabs: &[Slab], index: u32) -> &ScreenTri {
        &slabs[(index >> PLACE_BITS) as usize].tris[(index as usize) & (SLAB_LEN - 1)]
    }

    /// The shading of the triangle at `index` (G-buffer draws only).
    pub fn shading(slabs: &[Slab], index: u32) -> &Shading {
        &slabs[(index >> PLACE_BITS) as usize].shading[(index as usize) & (SLAB_LEN - 1)]
    }
}

/// The slabs of the triangles since the last flush, and emptied ones kept with their
/// buffers (allocated anew each frame, they cost page faults).
#[derive(Default)]
pub(crate) struct Arena {
    slabs: Vec<Slab>,
    spare: Vec<Slab>,
    /// The last slab is one single draws fill (not a chunk's, whose buffer would grow
    /// by copying).
    open: bool,
}

impl Arena {
    /// The index of the triangle at `place` of slab `slab`.
    #[inline(always)]
    pub fn index(slab: usize, place: usize) -> u32 {
        debug_assert!(slab < MAX_SLABS && place < SLAB_LEN);
        ((slab << PLACE_BITS) | place) as u32
    }

    pub fn slabs(&self) -> &[Slab] {
        &self.slabs
    }

    /// Whether `n` more slabs fit before the next flush.
    pub fn has_room_for(&self, n: usize) -> bool {
        self.slabs.len() + n <= MAX_SLABS
    }

    /// Whether [`Arena::slab_with_room`] finds room for `room` more triangles before the
    /// next flush.
    pub fn fits(&self, room: usize) -> bool {
        self.last_open_has(room) || self.has_room_for(1)
    }

    fn last_open_has(&self, room: usize) -> bool {
        self.open && self.slabs.last().is_some_and(|s| s.tris.len() + room <= SLAB_LEN)
    }

    /// The last slab if single draws fill it and it has room for `room` more triangles,
    /// else a new one; its number and the triangles it has room for.
    ///
    /// # Panics
    /// If a new slab is needed and none is left (a caller bug: it checks [`Arena::fits`]
    /// first).
    pub fn slab_with_room(&mut self, room: usize) -> (usize, usize) {
        if !self.last_open_has(room) {
            assert!(self.has_room_for(1), "no slab left before a flush");
            let s = self.spare.pop().unwrap_or_default();
            self.slabs.push(s);
            self.open = true;
        }
        let k = self.slabs.len() - 1;
        (k, SLAB_LEN - self.slabs[k].tris.len())
    }

    pub fn slab_mut(&mut self, k: usize) -> &mut Slab {
        &mut self.slabs[k]
    }

    /// Takes a chunk's triangles (and shading) over as a new slab, leaving the chunk the
    /// empty buffers of a spare one; its number.
    ///
    /// # Panics
    /// If the chunk has more than [`SLAB_LEN`] triangles or no slab is left (caller bugs:
    /// chunks are sized, and room checked, for this).
    pub fn adopt(&mut self, tris: &mut Vec<ScreenTri>, shading: &mut Vec<Shading>) -> usize {
        assert!(tris.len() <= SLAB_LEN && self.has_room_for(1), "chunk beyond the arena's slabs");
        let mut s = self.spare.pop().unwrap_or_default();
        std::mem::swap(&mut s.tris, tris);
        std::mem::swap(&mut s.shading, shading);
        self.slabs.push(s);
        self.open = false;
        self.slabs.len() - 1
    }

    /// Empties every slab, keeping the buffers: last first, so that the next frame's
    /// slabs take them in the order they had (a buffer then has the capacity that the
    /// same chunk needed, and grows by no copy).
    pub fn clear(&mut self) {
        for mut s in self.slabs.drain(..).rev() {
            s.tris.clear();
            s.shading.clear();
            self.spare.push(s);
        }
        self.open = false;
    }
}
