#!/usr/bin/env bash
# Builds hrrtcd, hrrtc-arm and hrrtc as static binaries (libzmq included)
# and the two images FROM scratch: no registry, no base image.
#
#   docker/build.sh            # images hrrtc/hrrtcd:local, hrrtc/hrrtc-arm:local
#   HRRTC_TAG=x docker/build.sh
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
tag=${HRRTC_TAG:-local}
host=$(rustc -vV | sed -n 's/^host: //p')
# crt-static needs an explicit --target, so that build scripts and proc
# macros are still built for the host as usual.
# Debug info stripped (the release profile keeps it for profiling): 65 MB
# binaries become about 15 MB.
RUSTFLAGS='-C target-feature=+crt-static -C strip=debuginfo' cargo build --release --locked \
    --target "$host" --target-dir target/static -p hrrtcd -p hrrtc-arm -p hrrtc
bin=target/static/$host/release

stage=$(mktemp -d)
trap 'rm -rf "$stage"' EXIT
mkdir -p "$stage/bin" "$stage/etc" "$stage/tmp" "$stage/state"
# /tmp for the guard's private ipc directories (sticky, as usual).
chmod 1777 "$stage/tmp"
chmod 0777 "$stage/state"
cp "$bin/hrrtcd" "$bin/hrrtc-arm" "$bin/hrrtc" "$stage/bin/"
cp -r scenes "$stage/scenes"
find "$stage/scenes" -type f ! -name '*.toml' ! -name '*.obj' ! -name '*.stl' -delete
# The static glibc resolves host names (compose's service names) itself:
# /etc/hosts, which Docker writes, then DNS through Docker's resolver.
printf 'hosts: files dns\n' > "$stage/etc/nsswitch.conf"
docker build -q -t "hrrtc/hrrtcd:$tag" -f docker/hrrtcd.Dockerfile "$stage"
docker build -q -t "hrrtc/hrrtc-arm:$tag" -f docker/hrrtc-arm.Dockerfile "$stage"
echo "built hrrtc/hrrtcd:$tag and hrrtc/hrrtc-arm:$tag"
