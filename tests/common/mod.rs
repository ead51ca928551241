//! A folder of its own for a test, under the system's temporary directory: emptied when
//! made, removed when the test passes, kept when it fails (to be looked at).

use std::path::{Path, PathBuf};

pub struct TempDir(PathBuf);

impl TempDir {
    /// `vislab-<name>-<process id>`, empty.
    pub fn new(name: &str) -> TempDir {
        let d = std::env::temp_dir().join(format!("vislab-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        TempDir(d)
    }
}

impl std::ops::Deref for TempDir {
    type Target = Path;

    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}
