//! The files users name. Reading (scenes, meshes): regular files only, no
//! larger than a cap, read whole before any parsing. A FIFO, a device such
//! as /dev/zero, a directory or a symlink to one is refused before it is
//! opened for reading, so a bad path can neither block a program nor fill
//! its memory. Writing (paths, summaries): atomically, so that a reader or
//! a crash sees the old file or the new one, never half of one, and never
//! through a symlink planted at the path.

use std::io::Read;
use std::path::{Path, PathBuf};

/// The largest scene file read (bytes).
pub const MAX_SCENE_BYTES: u64 = 16 << 20;
/// The largest mesh file read (bytes): room for the two million triangles a
/// mesh may have (`mesh::MAX_TRIANGLES`) as binary STL (100 MB) or as OBJ
/// with nine-digit coordinates (about 95 MB).
pub const MAX_MESH_BYTES: u64 = 128 << 20;

/// `path`'s bytes, if it is a regular file of at most `max` bytes; the error
/// says which rule failed (as an `io::Error`, for the callers' own types).
pub fn read_regular(path: &Path, max: u64) -> std::io::Result<Vec<u8>> {
    use std::io::{Error, ErrorKind};
    let refuse = |what: String| Error::new(ErrorKind::InvalidInput, what);
    // Follows symlinks: what counts is what would be read.
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(refuse(
            "not a regular file (a directory, FIFO, device or socket)".into(),
        ));
    }
    if meta.len() > max {
        return Err(refuse(format!(
            "{} bytes, more than the {max} bytes allowed",
            meta.len()
        )));
    }
    let file = open_nonblocking(path)?;
    // The path may have been swapped since: check what was opened.
    if !file.metadata()?.is_file() {
        return Err(refuse("not a regular file".into()));
    }
    let mut bytes = Vec::new();
    file.take(max + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max {
        return Err(refuse(format!("more than the {max} bytes allowed")));
    }
    Ok(bytes)
}

/// Writes `bytes` to `path` atomically: into a new file beside it (created
/// exclusively, so no symlink is followed), synced, then renamed over
/// `path` (which replaces a symlink there instead of writing through it),
/// and the directory synced. Missing parent directories are created.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir)?;
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(std::io::ErrorKind::InvalidInput, "the path names no file")
    })?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp = dir.join(tmp_name);
    let _ = std::fs::remove_file(&tmp);
    let result = (|| {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)?;
        // The rename itself is durable once the directory is.
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(unix)]
fn open_nonblocking(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    // O_NONBLOCK: a FIFO put in place after the check does not block open.
    std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(0o4000)
        .open(path)
}

#[cfg(not(unix))]
fn open_nonblocking(path: &Path) -> std::io::Result<std::fs::File> {
    std::fs::File::open(path)
}

/// `path` relative to `root`, or its file name alone when it is outside.
pub fn relative(path: PathBuf, root: &Path) -> PathBuf {
    let inside = root
        .canonicalize()
        .ok()
        .and_then(|real| {
            path.canonicalize()
                .ok()?
                .strip_prefix(real)
                .ok()
                .map(Path::to_owned)
        })
        .or_else(|| path.strip_prefix(root).ok().map(Path::to_owned));
    inside.unwrap_or_else(|| path.file_name().map(PathBuf::from).unwrap_or_default())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directories_devices_and_large_files_are_refused() {
        let dir = std::env::temp_dir().join(format!("hrrtc-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert!(read_regular(&dir, 100)
            .unwrap_err()
            .to_string()
            .contains("not a regular file"));
        if Path::new("/dev/zero").exists() {
            let e = read_regular(Path::new("/dev/zero"), 100).unwrap_err();
            assert!(e.to_string().contains("not a regular file"), "{e}");
        }
        let big = dir.join("big");
        std::fs::write(&big, vec![b'x'; 101]).unwrap();
        assert!(read_regular(&big, 100)
            .unwrap_err()
            .to_string()
            .contains("101 bytes"));
        assert_eq!(read_regular(&big, 101).unwrap().len(), 101);
    }

    #[cfg(unix)]
    #[test]
    fn atomic_writes_replace_a_planted_symlink_instead_of_following_it() {
        let dir = std::env::temp_dir().join(format!("hrrtc-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("precious.txt");
        std::fs::write(&target, "keep me").unwrap();
        let out = dir.join("path.json");
        let _ = std::fs::remove_file(&out);
        std::os::unix::fs::symlink(&target, &out).unwrap();
        write_atomic(&out, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep me");
        assert!(std::fs::symlink_metadata(&out)
            .unwrap()
            .file_type()
            .is_file());
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "new");
        // No temporary file is left behind.
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            .collect();
        assert!(left.is_empty());
        write_atomic(&dir.join("sub/dir/file"), b"x").unwrap();
        assert_eq!(std::fs::read(dir.join("sub/dir/file")).unwrap(), b"x");
    }
}
