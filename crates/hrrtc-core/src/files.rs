//! Reading the files users name (scenes, meshes): regular files only, no
//! larger than a cap, read whole before any parsing. A FIFO, a device such
//! as /dev/zero, a directory or a symlink to one is refused before it is
//! opened for reading, so a bad path can neither block a program nor fill
//! its memory.

use std::io::Read;
use std::path::Path;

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
}
