//! The page's files: its own, built into the binary, and three.js, read
//! from the directory it was installed in. Only the files listed here are
//! served; no path from a request reaches the file system.

use std::borrow::Cow;
use std::path::Path;

/// three.js's module build, relative to its package directory.
pub const THREE_MODULE: &str = "build/three.module.js";

const JS: &str = "text/javascript; charset=utf-8";

/// The page's own files, under `/`.
const OWN: &[(&str, &str, &[u8])] = &[
    (
        "/",
        "text/html; charset=utf-8",
        include_bytes!("../../web/index.html"),
    ),
    (
        "/index.html",
        "text/html; charset=utf-8",
        include_bytes!("../../web/index.html"),
    ),
    (
        "/style.css",
        "text/css; charset=utf-8",
        include_bytes!("../../web/style.css"),
    ),
    ("/app/main.js", JS, include_bytes!("../../web/app/main.js")),
    (
        "/app/msgpack.js",
        JS,
        include_bytes!("../../web/app/msgpack.js"),
    ),
    (
        "/app/connection.js",
        JS,
        include_bytes!("../../web/app/connection.js"),
    ),
    (
        "/app/scene.js",
        JS,
        include_bytes!("../../web/app/scene.js"),
    ),
    (
        "/app/roadmap.js",
        JS,
        include_bytes!("../../web/app/roadmap.js"),
    ),
    ("/app/hud.js", JS, include_bytes!("../../web/app/hud.js")),
    (
        "/app/input.js",
        JS,
        include_bytes!("../../web/app/input.js"),
    ),
    ("/app/xr.js", JS, include_bytes!("../../web/app/xr.js")),
    (
        "/app/device.js",
        JS,
        include_bytes!("../../web/app/device.js"),
    ),
];

/// three.js's files the page imports, under `/three/`, as laid out in the
/// npm package.
const THREE: &[&str] = &[THREE_MODULE, "examples/jsm/controls/OrbitControls.js"];

/// The content type and bytes for `path`, if it is one of the page's.
pub fn lookup(path: &str, three: &Path) -> Option<(&'static str, Cow<'static, [u8]>)> {
    let path = path.split('?').next().unwrap_or(path);
    if let Some((_, content_type, body)) = OWN.iter().find(|(p, ..)| *p == path) {
        return Some((content_type, Cow::Borrowed(*body)));
    }
    let file = THREE
        .iter()
        .find(|f| path.strip_prefix("/three/") == Some(**f))?;
    let body = hrrtc_core::files::read_regular(&three.join(file), 8 << 20).ok()?;
    Some((JS, Cow::Owned(body)))
}
