# /etc/vdmnav/onboard.yaml: shared by the onboard services (--config).
vehicle: uav1
zenoh:                 # clients of the router over mutual TLS (identity: each unit's --identity)
  mode: client
  connect: [tls/localhost:7447]
  multicast_scouting: false
ingest:
  clock: system_time
  servo_map: "3:throttle,1:surface,2:surface,4:surface"
time_sync:
  sigma_s: 0.002
  forget: 0.9995
recorder:
  log_time: arrival
vdm:
  platform: tp2
  latency: predict     # nav/vdm at once (predicted ahead); final epochs on nav/vdm/replay
gcs_bridge:
  log_rate_hz: 10      # rerun points per source per flight second
