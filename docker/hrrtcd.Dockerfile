# The planner daemon: a static binary in an empty image (no base image can
# be pulled, and none is needed). Built by docker/build.sh from its staging
# directory.
FROM scratch
COPY etc/ /etc/
COPY tmp/ /tmp/
COPY state/ /state/
COPY bin/hrrtcd /usr/bin/hrrtcd
COPY scenes/ /scenes/
USER 10001:10001
WORKDIR /state
ENTRYPOINT ["/usr/bin/hrrtcd"]
