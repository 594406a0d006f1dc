//! CURVE key files, as `hrrtc keygen` writes them and the daemon, the arm
//! and the command line read them.
//!
//! - `NAME.key`, the key pair (mode 0600, only its owner may read it):
//!   ```text
//!   # hrrtc CURVE key pair. Keep this file private.
//!   public = "rq:rM>}U?@Lns47E1%kR.o@n%FcmmsL/@{H8]yf7"
//!   secret = "JTKVSB%%)wK0E.X)V>+}o?pNmC{O&4W4b!Ni{Lh6"
//!   ```
//! - `NAME.pub`, the public key alone (`public = "..."`), to give to the
//!   other side.
//! - An allow-list of client keys: one key per line, as 40 Z85 characters
//!   or as a `.pub` file's line, so `cat *.pub > clients` makes one; `#`
//!   starts a comment.
//!
//! Keys are Z85 (ZeroMQ RFC 32), as in `zmq_curve_keypair` and pyzmq.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use crate::guard::curve::{KeyPair, KEY};
use crate::z85;

/// Key files are small; a larger file is not one.
const MAX_KEY_FILE: u64 = 1 << 20;

#[derive(Debug, thiserror::Error)]
pub enum KeyError {
    #[error("cannot read {}: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: {why}", path.display())]
    Format { path: PathBuf, why: String },
    #[error("cannot write {}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{0:?} is neither a Z85 key (40 characters) nor a key file")]
    NotAKey(String),
}

fn read(path: &Path) -> Result<String, KeyError> {
    let bytes =
        hrrtc_core::files::read_regular(path, MAX_KEY_FILE).map_err(|source| KeyError::Read {
            path: path.to_owned(),
            source,
        })?;
    String::from_utf8(bytes).map_err(|_| KeyError::Format {
        path: path.to_owned(),
        why: "not UTF-8 text".into(),
    })
}

/// The value of `name = "..."` lines, or bare keys, with line numbers.
/// Z85 uses `#` and `=`, so a comment is a line that starts with `#`, and
/// a value is quoted.
fn entries(text: &str) -> impl Iterator<Item = (usize, Option<&str>, &str)> {
    text.lines().enumerate().filter_map(|(i, line)| {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            return None;
        }
        let named = line.split_once('=').and_then(|(name, value)| {
            let name = name.trim();
            let value = value.trim();
            let quoted = value.strip_prefix('"')?.split('"').next()?;
            name.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_')
                .then_some((name, quoted))
        });
        Some(match named {
            Some((name, value)) if !name.is_empty() => (i + 1, Some(name), value),
            _ => (i + 1, None, line.split_whitespace().next().unwrap_or("")),
        })
    })
}

fn key_on_line(path: &Path, line: usize, value: &str) -> Result<[u8; KEY], KeyError> {
    z85::try_key(value).map_err(|e| KeyError::Format {
        path: path.to_owned(),
        // Never quoted: the value may be a secret. Why it is not a key
        // (its length, or a character that is not Z85) tells no secret.
        why: format!("line {line}: not a Z85 key of 40 characters ({e})"),
    })
}

/// A key pair from a `.key` file; its public key is checked against the
/// secret one.
pub fn load_pair(path: &Path) -> Result<KeyPair, KeyError> {
    let text = read(path)?;
    let (mut public, mut secret) = (None, None);
    for (line, name, value) in entries(&text) {
        match name {
            Some("public") => public = Some(key_on_line(path, line, value)?),
            Some("secret") => secret = Some(key_on_line(path, line, value)?),
            _ => {
                return Err(KeyError::Format {
                    path: path.to_owned(),
                    why: format!("line {line}: expected public = \"...\" or secret = \"...\""),
                })
            }
        }
    }
    let secret = secret.ok_or_else(|| KeyError::Format {
        path: path.to_owned(),
        why: "no secret key (is this a .pub file?)".into(),
    })?;
    let pair = KeyPair::from_secret(secret);
    if public.is_some_and(|p| p != pair.public) {
        return Err(KeyError::Format {
            path: path.to_owned(),
            why: "the public key is not the secret key's".into(),
        });
    }
    warn_if_readable_by_others(path);
    Ok(pair)
}

#[cfg(unix)]
fn warn_if_readable_by_others(path: &Path) {
    use std::os::unix::fs::PermissionsExt;
    if let Ok(m) = std::fs::metadata(path) {
        if m.permissions().mode() & 0o077 != 0 {
            tracing::warn!(file = %path.display(), "a secret key file that others can read: chmod 600 it");
        }
    }
}

#[cfg(not(unix))]
fn warn_if_readable_by_others(_: &Path) {}

/// A public key given as 40 Z85 characters, or as a file holding one (a
/// `.pub` or `.key` file).
pub fn public_key(arg: &str) -> Result<[u8; KEY], KeyError> {
    // A file first: a 40-character path of letters, digits, `/`, `.` and
    // `-` is valid Z85 too.
    let path = Path::new(arg);
    if !path.exists() {
        return z85::key(arg).ok_or_else(|| KeyError::NotAKey(arg.chars().take(60).collect()));
    }
    let text = read(path)?;
    let mut found = None;
    for (line, name, value) in entries(&text) {
        match name {
            Some("public") | None => found = Some(key_on_line(path, line, value)?),
            Some(_) => {}
        }
    }
    found.ok_or_else(|| KeyError::Format {
        path: path.to_owned(),
        why: "no public key".into(),
    })
}

/// The client keys in an allow-list file.
pub fn load_allowed(path: &Path) -> Result<HashSet<[u8; KEY]>, KeyError> {
    let text = read(path)?;
    let mut keys = HashSet::new();
    for (line, name, value) in entries(&text) {
        if matches!(name, None | Some("public")) {
            keys.insert(key_on_line(path, line, value)?);
        } else {
            return Err(KeyError::Format {
                path: path.to_owned(),
                why: format!("line {line}: expected a public key"),
            });
        }
    }
    if keys.is_empty() {
        return Err(KeyError::Format {
            path: path.to_owned(),
            why: "no client key: nobody could connect".into(),
        });
    }
    Ok(keys)
}

/// The text of a `.pub` file for `public`.
pub fn public_text(public: &[u8; KEY]) -> String {
    format!(
        "# hrrtc CURVE public key.\npublic = \"{}\"\n",
        z85::encode(public).expect("32 bytes")
    )
}

/// Writes a new key pair as `STEM.key` (mode 0600) and `STEM.pub`; never
/// overwrites either. Returns the pair.
pub fn write_pair(stem: &Path) -> Result<KeyPair, KeyError> {
    use std::io::Write;
    let pair = KeyPair::generate();
    let key = stem.with_extension("key");
    let public = stem.with_extension("pub");
    for p in [&key, &public] {
        if std::fs::symlink_metadata(p).is_ok() {
            return Err(KeyError::Write {
                path: p.clone(),
                source: std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    "already exists; remove it to make a new key",
                ),
            });
        }
    }
    let z = |k: &[u8; KEY]| z85::encode(k).expect("32 bytes");
    let secret_text = format!(
        "# hrrtc CURVE key pair. Keep this file private.\npublic = \"{}\"\nsecret = \"{}\"\n",
        z(&pair.public),
        z(&pair.secret_bytes())
    );
    let write = |path: &Path, text: &str, mode: u32| -> Result<(), KeyError> {
        let err = |source| KeyError::Write {
            path: path.to_owned(),
            source,
        };
        let mut o = std::fs::OpenOptions::new();
        o.write(true).create_new(true);
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt;
            o.mode(mode);
        }
        let mut f = o.open(path).map_err(err)?;
        f.write_all(text.as_bytes()).map_err(err)?;
        f.sync_all().map_err(err)
    };
    write(&key, &secret_text, 0o600)?;
    write(&public, &public_text(&pair.public), 0o644)?;
    Ok(pair)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("hrrtc-keys-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn written_keys_read_back_and_make_an_allow_list() {
        let d = scratch("roundtrip");
        let a = write_pair(&d.join("daemon")).unwrap();
        let b = write_pair(&d.join("arm")).unwrap();
        assert!(write_pair(&d.join("arm")).is_err(), "never overwrites");
        let back = load_pair(&d.join("daemon.key")).unwrap();
        assert_eq!(back.public, a.public);
        assert_eq!(back.secret_bytes(), a.secret_bytes());
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(d.join("daemon.key"))
                .unwrap()
                .permissions()
                .mode();
            assert_eq!(mode & 0o777, 0o600);
        }
        assert_eq!(
            public_key(d.join("arm.pub").to_str().unwrap()).unwrap(),
            b.public
        );
        let z = z85::encode(&b.public).unwrap();
        assert_eq!(public_key(&z).unwrap(), b.public);
        // `cat *.pub > clients`, plus a bare key and comments.
        let list = format!(
            "{}{}# a comment\n{z}  the arm\n",
            std::fs::read_to_string(d.join("daemon.pub")).unwrap(),
            std::fs::read_to_string(d.join("arm.pub")).unwrap()
        );
        std::fs::write(d.join("clients"), list).unwrap();
        let allowed = load_allowed(&d.join("clients")).unwrap();
        assert_eq!(allowed, [a.public, b.public].into_iter().collect());
    }

    #[test]
    fn broken_key_files_are_refused_without_quoting_them() {
        let d = scratch("broken");
        let secretish = "JTKVSB%%)wK0E.X)V>+}o?pNmC{O&4W4b!Ni{Lh";
        std::fs::write(d.join("bad.key"), format!("secret = \"{secretish}\"\n")).unwrap();
        let e = load_pair(&d.join("bad.key")).unwrap_err().to_string();
        assert!(e.contains("line 1") && !e.contains(secretish), "{e}");
        let pair = write_pair(&d.join("ok")).unwrap();
        let mismatched = format!(
            "public = \"{}\"\nsecret = \"{}\"\n",
            z85::encode(&KeyPair::generate().public).unwrap(),
            z85::encode(&pair.secret_bytes()).unwrap()
        );
        std::fs::write(d.join("mismatch.key"), mismatched).unwrap();
        assert!(load_pair(&d.join("mismatch.key"))
            .unwrap_err()
            .to_string()
            .contains("not the secret key's"));
        assert!(load_pair(&d.join("ok.pub")).is_err());
        // 40 characters, one of them not Z85: libzmq refuses it, and so
        // must the key file, rather than take a key with zeros at its end.
        let mut tilde = z85::encode(&pair.public).unwrap();
        tilde.replace_range(39.., "~");
        std::fs::write(d.join("tilde"), format!("{tilde}\n")).unwrap();
        let e = load_allowed(&d.join("tilde")).unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("alphabet"), "{e}");
        assert!(public_key(&tilde).is_err());
        std::fs::write(d.join("empty"), "# nobody\n").unwrap();
        assert!(load_allowed(&d.join("empty")).is_err());
        assert!(public_key("not a key").is_err());
    }
}
