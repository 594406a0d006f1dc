# The paper's two computers as two containers on a private network:
# hrrtcd (the planner daemon) and hrrtc-arm (the virtual haptic arm and its
# simulated operator), CURVE on every socket. The daemon's ports are not
# published to the host; add docker/compose.publish.yml to publish them.
#
#   docker/build.sh                      # static binaries, then the images
#   HRRTC_KEYS=/path/to/keys HRRTC_STATE=/path/to/state \
#     docker-compose -f docker/compose.yml up
#
# HRRTC_KEYS holds daemon.key, daemon.pub, arm.key, arm.pub and clients
# (the allow-list: `cat arm.pub probe.pub > clients`), made with
# `hrrtc keygen`. HRRTC_STATE receives the checkpoint, the path and the
# summary. Both must be readable (and STATE writable) by HRRTC_UID.
version: "3.7"

services:
  hrrtcd:
    image: hrrtc/hrrtcd:${HRRTC_TAG:-local}
    user: "${HRRTC_UID:-10001}:${HRRTC_GID:-10001}"
    command:
      - --scene=/scenes/${HRRTC_SCENE:-wall_hole}.toml
      - --scene-dir=/scenes
      - --start
      - --device=tcp://0.0.0.0:5560
      - --publish=tcp://0.0.0.0:5561
      - --control=tcp://0.0.0.0:5562
      - --curve-secret=/keys/daemon.key
      - --curve-clients=/keys/clients
      - --device-key=/keys/arm.pub
      - --checkpoint=/state/checkpoint.bin
      - --checkpoint-every=${HRRTC_CHECKPOINT_EVERY:-1}
      - --resume
      - --path-out=/state/path.json
      - --summary-out=/state/summary.json
    volumes:
      - ${HRRTC_KEYS:-./keys}:/keys:ro
      - ${HRRTC_STATE:-./state}:/state
    networks: [link]
    stop_signal: SIGTERM

  arm:
    image: hrrtc/hrrtc-arm:${HRRTC_TAG:-local}
    user: "${HRRTC_UID:-10001}:${HRRTC_GID:-10001}"
    command:
      - --scene=/scenes/${HRRTC_SCENE:-wall_hole}.toml
      - --connect=hrrtcd
      - --curve-secret=/keys/arm.key
      - --server-key=/keys/daemon.pub
      - --duration=${HRRTC_ARM_SECONDS:-3600}
    volumes:
      - ${HRRTC_KEYS:-./keys}:/keys:ro
    networks: [link]
    depends_on: [hrrtcd]

networks:
  # No route out: the two sides see each other and nothing else.
  link:
    internal: true
