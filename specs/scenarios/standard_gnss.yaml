# The real boat's positioning (Persson & Wahlberg): NMEA GNSS at 1 Hz with σ ≈ 0.5 m instead of
# RTK, with the drone's downward camera on the deck marker and UWB ranging to the stern deck.
# The drone returns to the boat cruising at 3 m/s as in Fig. 8; near the deck the relative
# sensors make the touchdown as precise as with RTK: their fixes pull in the boat's position,
# and the camera's relative heights (and steep UWB ranges) dominate the 1 Hz, σ 1 m GNSS
# heights in the deck's heave fit. The final descent waits for the relative lock.
name: standard_gnss
description: boat with 1 Hz / 0.5 m NMEA GNSS, drone with a marker camera and UWB; calm air and sea
seed: 16
duration_s: 60
boat:
  speed: 3.0
  heading_deg: 0
  gnss: standard
drone:
  x: -20
  y: 5
  z: 8
  vx: 3.0
sensing:
  camera: {}
  uwb: {}
landing:
  require_relative_lock: true
