# Publishes the daemon's three ports on the host's loopback, for a front
# end running on the host: add with -f docker/compose.publish.yml. The
# network must then not be internal.
version: "3.7"
services:
  hrrtcd:
    ports:
      - "127.0.0.1:5560:5560"
      - "127.0.0.1:5561:5561"
      - "127.0.0.1:5562:5562"
networks:
  link:
    internal: false
