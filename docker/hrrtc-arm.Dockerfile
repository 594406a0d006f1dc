# The virtual haptic arm with its simulated operator, and the `hrrtc`
# command line (for `hrrtc status` against the daemon). Static binaries in
# an empty image, built by docker/build.sh from its staging directory.
FROM scratch
COPY etc/ /etc/
COPY tmp/ /tmp/
COPY bin/hrrtc-arm bin/hrrtc /usr/bin/
COPY scenes/ /scenes/
USER 10001:10001
ENTRYPOINT ["/usr/bin/hrrtc-arm"]
