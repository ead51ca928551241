//! # vislab-ao
//!
//! Screen-space ambient occlusion (thesis chapter 5): the SSAO estimators, temporal SSAO
//! and the ray-traced reference will live here, on the G-buffers of `vislab-raster`.
//! Nothing is implemented yet (issue 6).
