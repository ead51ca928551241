//! The draw triangles recorded since the last flush, which the tiles' bins index: slabs of
//! at most 2²⁰ set-up triangles, an index naming its slab in the high bits and the place
//! in it in the low ones. Each task of `draw_many` hands its chunk's triangles over as a
//! slab of their own, so they are not copied into one array for the frame (that copy ran
//! on one thread, a serial step of every parallel frame); single draws fill a slab of
//! their own while it has room. Past 2¹¹ slabs before a flush, triangles are copied into
//! slabs with room.

use crate::draw_call::Shading;
use crate::rasterizer::QUERY_BIT;
use crate::setup::ScreenTri;

/// Bits of an index for the place in its slab.
const PLACE_BITS: u32 = 20;

/// The most triangles a slab holds.
pub(crate) const SLAB_LEN: usize = 1 << PLACE_BITS;

/// The most slabs between two flushes: their indices stay below [`QUERY_BIT`].
const MAX_SLABS: usize = (QUERY_BIT >> PLACE_BITS) as usize;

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

    /// The slab single draws fill, with room for `room` more triangles: the last if it is
    /// one, else a new one; with every slab in use, the first with room, which grows by
    /// copying (a flush here would move the hierarchical-z statistics, and with them the
    /// simulated device's figures, by how draws fall into slabs, which depends on the
    /// thread count). Its number and the triangles it has room for.
    ///
    /// # Panics
    /// If no slab has room: the arena then holds about 2³¹ triangles.
    pub fn slab_with_room(&mut self, room: usize) -> (usize, usize) {
        let open = self.open && self.slabs.last().is_some_and(|s| s.tris.len() + room <= SLAB_LEN);
        let k = if open {
            self.slabs.len() - 1
        } else if let Some(k) = self.push_spare() {
            self.open = true;
            k
        } else {
            self.with_room(room)
        };
        (k, SLAB_LEN - self.slabs[k].tris.len())
    }

    pub fn slab_mut(&mut self, k: usize) -> &mut Slab {
        &mut self.slabs[k]
    }

    /// Takes a chunk's triangles (and shading) over as a new slab, leaving the chunk the
    /// empty buffers of a spare one; with every slab in use, copies them into the first
    /// slab with room instead (see [`Arena::slab_with_room`]). The slab and where in it
    /// the chunk starts.
    ///
    /// # Panics
    /// If the chunk has more than [`SLAB_LEN`] triangles (a caller bug: chunks are sized
    /// for this), or as [`Arena::slab_with_room`].
    pub fn take(&mut self, tris: &mut Vec<ScreenTri>, shading: &mut Vec<Shading>) -> (usize, usize) {
        assert!(tris.len() <= SLAB_LEN, "chunk beyond a slab");
        if let Some(k) = self.push_spare() {
            let s = &mut self.slabs[k];
            std::mem::swap(&mut s.tris, tris);
            std::mem::swap(&mut s.shading, shading);
            self.open = false;
            return (k, 0);
        }
        let k = self.with_room(tris.len());
        let s = &mut self.slabs[k];
        let first = s.tris.len();
        s.tris.append(tris);
        s.shading.append(shading);
        (k, first)
    }

    /// A new (emptied) slab while fewer than 2¹¹ are in use; its number.
    fn push_spare(&mut self) -> Option<usize> {
        (self.slabs.len() < MAX_SLABS).then(|| {
            let s = self.spare.pop().unwrap_or_default();
            self.slabs.push(s);
            self.slabs.len() - 1
        })
    }

    /// The first slab with room for `room` more triangles.
    fn with_room(&self, room: usize) -> usize {
        self.slabs.iter().position(|s| s.tris.len() + room <= SLAB_LEN).expect("the draw arena is full")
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
