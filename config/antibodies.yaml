# Calibrated by `idiotypic calibrate paper-s1 --out results/calibration-s1 --trials 512`: trial-0366 of study results/calibration-s1/study.db (plan 80aa0cc6ff0741c6), distance 0.5372.
# The base file follows with the calibrated values in place.
# Table II (reconstructed; see README "Reconstructed tables"). The paper's table is lost.
# speed: fraction of max_speed (m/s). turn_deg: heading change over one arbitration period,
# positive = left (counter-clockwise, REP-103). Behaviours with a target instead of a fixed
# turn: "max_sector" (wander toward the sector of maximum reading), "away_from_min"
# (turn away from the minimum-reading sector), "marker" (toward the largest marker blob).
max_speed: 2.0          # M, m/s
period: 1.0             # s, one arbitration period
track_turn_deg: 57.4106 # track marker: heading change when the blob sits at the image edge
antibodies:
  - {id: 0,  name: forward fast,         type: forward, speed: 0.468272, turn_deg: 0}
  - {id: 1,  name: veer right,           type: forward, speed: 0.307641, turn_deg: -13.643}
  - {id: 2,  name: veer left,            type: forward, speed: 0.307641, turn_deg: 13.643}
  - {id: 3,  name: wander to open space, type: wander,  speed: 0.310722, target: max_sector}
  - {id: 4,  name: turn right,           type: forward, speed: 0.176467, turn_deg: -37.7523}
  - {id: 5,  name: turn left,            type: forward, speed: 0.176467, turn_deg: 37.7523}
  - {id: 6,  name: spin right,           type: spin,    speed: 0.113731, turn_deg: -65.4733}
  - {id: 7,  name: spin left,            type: spin,    speed: 0.113731, turn_deg: 65.4733}
  - {id: 8,  name: crawl hard right,     type: forward, speed: 0.193152, turn_deg: -35.8785}
  - {id: 9,  name: crawl hard left,      type: forward, speed: 0.193152, turn_deg: 35.8785}
  - {id: 10, name: reverse left,         type: reverse, speed: -0.451833, turn_deg: 29.0545}
  - {id: 11, name: reverse right,        type: reverse, speed: -0.451833, turn_deg: -29.0545}
  - {id: 12, name: avoid,                type: forward, speed: 0.123694, turn_deg: 15.7658, target: away_from_min}
  - {id: 13, name: reverse fast,         type: reverse, speed: -0.651935, turn_deg: 0}
  - {id: 14, name: reverse slow,         type: reverse, speed: -0.272983, turn_deg: 0}
  - {id: 15, name: track marker,         type: track,   speed: 0.158458, target: marker}
# Antibodies the weak learning scheme over-penalises (paper section V-E).
obstacle_avoidance: [1, 2, 4, 5, 6, 7, 8, 9, 12]
