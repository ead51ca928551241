//! How glibc's allocator keeps freed memory. A frame's large buffers (the frame read back,
//! the draw calls, the setup's parts) are freed and allocated again every frame. Freed on
//! rayon's worker threads, whose arenas hand top memory back to the system past a small
//! dynamic threshold, they came back as fresh pages: in 19 of 30 invocations of
//! `vislab bench raster --threads 2 --only city`, up to 60,800 page faults instead of
//! 21,600 (about 1,800 more a frame), and the frame 1.22× slower; on one thread, none
//! after the first frames (the lab notebook has the measurements). Fixed thresholds keep
//! that memory in the process, so a frame reuses its pages; no result depends on it.

/// Allocations at least this large are mapped on their own, smaller ones come from the
/// arenas: 32 MiB, the most glibc's own dynamic threshold rises to on 64-bit systems, and
/// above a 1080p frame's largest buffers (normals and motion, 25 MB each).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const MMAP_THRESHOLD: libc::c_int = 32 << 20;

/// Free memory at the top of an arena is handed back only beyond this much.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const TRIM_THRESHOLD: libc::c_int = 1 << 30;

/// Sets the thresholds (glibc only; elsewhere the allocator's own policy stays). Called at
/// the start of `main`, before any thread, so every arena and allocation follows them.
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: `mallopt` is thread-safe (it takes the allocator's lock) and only changes two
    // of its parameters; a refused value (return 0) leaves that parameter as it was.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD);
        libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD);
    }
}
