//! Conventions shared by every experiment: an output folder that receives
//! `summary.json`, `frames.csv` and charts, and progress bars for long steps.
//!
//! Outputs go only under the folder given with `--out`. An existing non-empty folder is
//! refused unless `--force` is given or vislab itself wrote it before (it holds the
//! marker file [`MARKER`]), so re-running a command refreshes its own output but never
//! overwrites anything else.

use crate::error::{Error, Result};
use indicatif::{ProgressBar, ProgressStyle};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Marks a folder as written by vislab.
pub const MARKER: &str = ".vislab-out";

/// An experiment's output folder.
#[derive(Clone, Debug)]
pub struct OutDir {
    root: PathBuf,
}

impl OutDir {
    /// Creates (or reuses, see the module documentation) the folder `root`.
    pub fn create(root: &Path, force: bool) -> Result<OutDir> {
        let input = format!("--out {}", root.display());
        if root.exists() {
            if !root.is_dir() {
                return Err(Error::new(input, "exists and is not a folder"));
            }
            let mut entries = std::fs::read_dir(root).map_err(|e| Error::io(root, e))?;
            let empty = entries.next().is_none();
            if !empty && !force && !root.join(MARKER).exists() {
                return Err(Error::new(
                    input,
                    "folder exists, is not empty and was not written by vislab (use --force to write into it)",
                ));
            }
        }
        std::fs::create_dir_all(root).map_err(|e| Error::io(root, e))?;
        std::fs::write(root.join(MARKER), "written by vislab\n").map_err(|e| Error::io(root, e))?;
        Ok(OutDir { root: root.to_path_buf() })
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The path of `name` inside the folder. Names are vislab's own, relative and
    /// without `..`; subfolders are created.
    pub fn path(&self, name: &str) -> Result<PathBuf> {
        let rel = Path::new(name);
        if rel.is_absolute() || rel.components().any(|c| matches!(c, std::path::Component::ParentDir)) {
            return Err(Error::new(name, "output names must stay inside --out"));
        }
        let p = self.root.join(rel);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
        }
        Ok(p)
    }

    pub fn write(&self, name: &str, bytes: impl AsRef<[u8]>) -> Result<PathBuf> {
        let p = self.path(name)?;
        std::fs::write(&p, bytes).map_err(|e| Error::io(&p, e))?;
        Ok(p)
    }

    /// Writes pretty JSON with a final newline.
    pub fn write_json(&self, name: &str, value: &serde_json::Value) -> Result<PathBuf> {
        let mut s = serde_json::to_string_pretty(value).map_err(|e| Error::new(name, e.to_string()))?;
        s.push('\n');
        self.write(name, s)
    }

    /// Writes a CSV table: a header row, then one row per record.
    pub fn write_csv(&self, name: &str, header: &[&str], rows: &[Vec<String>]) -> Result<PathBuf> {
        self.write(name, csv(header, rows))
    }
}

/// Refuses a list option (`--algorithms`, `--methods`) that names an entry twice: it would
/// run twice and its results would overwrite each other's.
pub fn named_once(option: &str, names: &[String]) -> Result<()> {
    match names.iter().enumerate().find(|(i, n)| names[..*i].contains(n)) {
        Some((_, n)) => Err(Error::new(format!("{option} {}", names.join(",")), format!("{n} is named twice"))),
        None => Ok(()),
    }
}

/// A CSV table as text; fields with commas or quotes are quoted.
pub fn csv(header: &[&str], rows: &[Vec<String>]) -> String {
    let field = |f: &str| {
        if f.contains([',', '"', '\n']) {
            format!("\"{}\"", f.replace('"', "\"\""))
        } else {
            f.to_string()
        }
    };
    let mut s = header.iter().map(|h| field(h)).collect::<Vec<_>>().join(",");
    s.push('\n');
    for r in rows {
        let _ = writeln!(s, "{}", r.iter().map(|f| field(f)).collect::<Vec<_>>().join(","));
    }
    s
}

/// A progress bar on stderr for a step of `len` units; it draws nothing when stderr is
/// not a terminal.
pub fn progress(len: u64, message: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template("{msg:24} [{bar:40}] {pos}/{len} {elapsed}") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(message.to_string());
    bar
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_foreign_non_empty_folders() {
        let dir = std::env::temp_dir().join(format!("vislab-outdir-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("precious.txt"), "keep").unwrap();
        let e = OutDir::create(&dir, false).unwrap_err();
        assert!(e.message.contains("--force"), "{e}");
        let out = OutDir::create(&dir, true).unwrap();
        // Now marked: reuse without --force is allowed.
        OutDir::create(&dir, false).unwrap();
        assert!(out.path("../escape.txt").is_err());
        assert!(out.path("/etc/passwd").is_err());
        assert_eq!(std::fs::read_to_string(dir.join("precious.txt")).unwrap(), "keep");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn csv_quotes_when_needed() {
        let s = csv(&["a", "b"], &[vec!["1".into(), "x,y".into()], vec!["say \"hi\"".into(), "2".into()]]);
        assert_eq!(s, "a,b\n1,\"x,y\"\n\"say \"\"hi\"\"\",2\n");
    }
}
