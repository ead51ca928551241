//! Input files named on the command line (OBJ scenes, device scripts, view cell files),
//! read whole, and only if they are regular files: a device such as `/dev/zero` would be
//! read until memory ran out, a FIFO would block.

use crate::error::{Error, Result};
use std::path::Path;

/// The bytes of the regular file at `path`.
pub fn read(path: &Path) -> Result<Vec<u8>> {
    regular(path)?;
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// The text of the regular file at `path`.
pub fn read_text(path: &Path) -> Result<String> {
    regular(path)?;
    std::fs::read_to_string(path).map_err(|e| Error::io(path, e))
}

fn regular(path: &Path) -> Result<()> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.is_file() {
        Ok(())
    } else {
        Err(Error::new(path.display().to_string(), "not a regular file"))
    }
}
