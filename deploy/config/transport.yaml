# The loopback-only DDS configuration every SceneBot process uses by default. All keys optional.
transport:
  vendor: cyclonedds          # or fastdds
  domain_id: 0                # 0..232
  interface: 127.0.0.1        # the only interface used
  peers: [127.0.0.1]          # unicast discovery peers (lo has no multicast)
  multicast: false            # true: discovery by multicast on `interface` too, as the G1's firmware
                              # (then peers default to none); README "Running on two machines"
  socket_buffer_bytes: 4194304  # 4 MiB: 20k-point clouds at 10 Hz lose nothing
  max_participants: 32        # per domain and host (Fast DDS default 4, Cyclone 9)
  announce_period_ms: 500     # participant announcements; Fast DDS default 3 s
  # security:                 # DDS-Security (docs/SECURITY.md); off unless set (or SCENEBOT_SECURITY_DIR)
  #   dir: /etc/scenebot/security   # scripts/security/make_ca.sh's output; relative: from this file's folder
  #   identity: policy              # default: the service's own
