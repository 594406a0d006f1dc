//! `hrrtc keygen`: a key pair the daemon and the arm read back, private to
//! its owner, never overwritten.

mod common;

use common::hrrtc;

#[test]
fn keygen_writes_a_private_pair_and_never_overwrites() {
    let dir = std::env::temp_dir().join(format!("hrrtc-keygen-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let stem = dir.join("arm");
    let out = hrrtc(&["keygen", stem.to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed = String::from_utf8(out.stdout).unwrap();
    let public =
        hrrtc_link::keys::public_key(stem.with_extension("pub").to_str().unwrap()).unwrap();
    assert_eq!(hrrtc_link::guard::z85::key(printed.trim()), Some(public));
    let pair = hrrtc_link::keys::load_pair(&stem.with_extension("key")).unwrap();
    assert_eq!(pair.public, public);
    use std::os::unix::fs::PermissionsExt;
    let mode = std::fs::metadata(stem.with_extension("key"))
        .unwrap()
        .permissions()
        .mode();
    assert_eq!(
        mode & 0o077,
        0,
        "the key file is readable by others: {mode:o}"
    );

    let again = hrrtc(&["keygen", stem.to_str().unwrap()]);
    assert_eq!(again.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&again.stderr).contains("already exists"));
    assert_eq!(
        hrrtc_link::keys::load_pair(&stem.with_extension("key"))
            .unwrap()
            .public,
        public,
        "the first pair was overwritten"
    );
}

#[test]
fn keygen_into_a_missing_directory_says_why_once() {
    let out = hrrtc(&["keygen", "/nonexistent/hrrtc-keys/arm"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("/nonexistent/hrrtc-keys/arm.key"), "{err}");
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
}
