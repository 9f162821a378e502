//! Atomic file writes: the content goes to a temporary file in the target's own folder, which is
//! then renamed over the target, so a reader (or a run killed mid-write) sees the old file or the
//! new one, never a part. On any error the temporary file is removed.

use std::io;
use std::path::{Path, PathBuf};

/// A failed atomic write: the target path and the underlying i/o error.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {source}", path.display())]
pub struct WriteError {
    pub path: PathBuf,
    #[source]
    pub source: io::Error,
}

impl From<WriteError> for io::Error {
    fn from(e: WriteError) -> Self {
        io::Error::new(e.source.kind(), e)
    }
}

/// `.NAME.tmpPID` beside `path` (with `keep_ext`, `.NAME.tmpPID.EXT`, for writers that pick the
/// format from the extension).
fn temp_path(path: &Path, keep_ext: bool) -> Result<PathBuf, WriteError> {
    let name = path.file_name().ok_or_else(|| WriteError {
        path: path.to_path_buf(),
        source: io::Error::new(io::ErrorKind::InvalidInput, "the path names no file"),
    })?;
    let mut tmp = format!(".{}.tmp{}", name.to_string_lossy(), std::process::id());
    if keep_ext {
        if let Some(ext) = path.extension() {
            tmp.push('.');
            tmp.push_str(&ext.to_string_lossy());
        }
    }
    Ok(path.with_file_name(tmp))
}

/// Write `bytes` to `path` atomically: a temporary file `.NAME.tmpPID` in the same folder, then a
/// rename over `path`. The folder must exist. Nothing is left behind on an error (e.g. when `path`
/// is a directory); the error names `path`.
pub fn write_atomic(path: impl AsRef<Path>, bytes: impl AsRef<[u8]>) -> Result<(), WriteError> {
    let path = path.as_ref();
    let tmp = temp_path(path, false)?;
    let written = std::fs::write(&tmp, bytes.as_ref());
    finish(path, &tmp, written)
}

/// Write `path` atomically through `write`, which is handed the temporary path to create (named
/// `.NAME.tmpPID.EXT`: it keeps the extension, for encoders that choose the format by it). On an
/// error of `write` or of the rename the temporary file is removed and the error returned.
pub fn write_atomic_with<E: From<WriteError>>(
    path: impl AsRef<Path>,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    let path = path.as_ref();
    let tmp = temp_path(path, true)?;
    if let Err(e) = write(&tmp) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    Ok(finish(path, &tmp, Ok(()))?)
}

/// Rename `tmp` over `path` if it was written; remove it otherwise or if the rename fails.
fn finish(path: &Path, tmp: &Path, written: io::Result<()>) -> Result<(), WriteError> {
    let res = written.and_then(|()| std::fs::rename(tmp, path));
    res.map_err(|source| {
        let _ = std::fs::remove_file(tmp);
        WriteError {
            path: path.to_path_buf(),
            source,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("bubbly-atomic-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn writes_and_replaces() {
        let d = scratch("replace");
        let p = d.join("a.txt");
        write_atomic(&p, "one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        assert_eq!(entries(&d), ["a.txt"]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    /// Writing over a directory fails, names the path and leaves no temporary file.
    #[test]
    fn a_directory_target_fails_cleanly() {
        let d = scratch("dir");
        let p = d.join("sub");
        std::fs::create_dir(&p).unwrap();
        std::fs::write(p.join("keep"), "x").unwrap();
        let e = write_atomic(&p, "text").unwrap_err();
        assert_eq!(e.path, p);
        assert!(
            e.to_string()
                .starts_with(&format!("cannot write {}: ", p.display()))
        );
        assert_eq!(entries(&d), ["sub"]);
        let io: io::Error = e.into();
        assert!(io.to_string().contains("cannot write"));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_missing_folder_or_name_fails() {
        let d = scratch("missing");
        let e = write_atomic(d.join("no/such/file"), "x").unwrap_err();
        assert_eq!(e.source.kind(), io::ErrorKind::NotFound);
        assert!(write_atomic(Path::new("/"), "x").is_err());
        assert!(entries(&d).is_empty());
        std::fs::remove_dir_all(&d).unwrap();
    }

    /// The writer sees a temporary path with the target's extension; its error removes the file.
    #[test]
    fn with_a_writer() {
        let d = scratch("with");
        let p = d.join("pic.png");
        write_atomic_with(&p, |tmp| -> Result<(), WriteError> {
            assert_eq!(tmp.extension().unwrap(), "png");
            assert_eq!(tmp.parent(), p.parent());
            std::fs::write(tmp, "img").unwrap();
            Ok(())
        })
        .unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "img");
        let r = write_atomic_with(d.join("other.png"), |tmp| -> Result<(), io::Error> {
            std::fs::write(tmp, "half").unwrap();
            Err(io::Error::other("encoder failed"))
        });
        assert_eq!(r.unwrap_err().to_string(), "encoder failed");
        assert_eq!(entries(&d), ["pic.png"]);
        std::fs::remove_dir_all(&d).unwrap();
    }
}
