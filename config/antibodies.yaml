# Table II (reconstructed; see README "Reconstructed tables"). The paper's table is lost.
# speed: fraction of max_speed (m/s). turn_deg: heading change over one arbitration period,
# positive = left (counter-clockwise, REP-103). Behaviours with a target instead of a fixed
# turn: "max_sector" (wander toward the sector of maximum reading), "away_from_min"
# (turn away from the minimum-reading sector), "marker" (toward the largest marker blob).
max_speed: 2.0          # M, m/s
period: 1.0             # s, one arbitration period
track_turn_deg: 30      # track marker: heading change when the blob sits at the image edge
antibodies:
  - {id: 0,  name: forward fast,         type: forward, speed: 1.0,   turn_deg: 0}
  - {id: 1,  name: veer right,           type: forward, speed: 0.5,   turn_deg: -15}
  - {id: 2,  name: veer left,            type: forward, speed: 0.5,   turn_deg: 15}
  - {id: 3,  name: wander to open space, type: wander,  speed: 0.5,   target: max_sector}
  - {id: 4,  name: turn right,           type: forward, speed: 0.25,  turn_deg: -30}
  - {id: 5,  name: turn left,            type: forward, speed: 0.25,  turn_deg: 30}
  - {id: 6,  name: spin right,           type: spin,    speed: 0.0,   turn_deg: -45}
  - {id: 7,  name: spin left,            type: spin,    speed: 0.0,   turn_deg: 45}
  - {id: 8,  name: crawl hard right,     type: forward, speed: 0.1,   turn_deg: -60}
  - {id: 9,  name: crawl hard left,      type: forward, speed: 0.1,   turn_deg: 60}
  - {id: 10, name: reverse left,         type: reverse, speed: -0.25, turn_deg: 30}
  - {id: 11, name: reverse right,        type: reverse, speed: -0.25, turn_deg: -30}
  - {id: 12, name: avoid,                type: forward, speed: 0.1,   turn_deg: 45, target: away_from_min}
  - {id: 13, name: reverse fast,         type: reverse, speed: -0.5,  turn_deg: 0}
  - {id: 14, name: reverse slow,         type: reverse, speed: -0.25, turn_deg: 0}
  - {id: 15, name: track marker,         type: track,   speed: 0.5,   target: marker}
# Antibodies the weak learning scheme over-penalises (paper section V-E).
obstacle_avoidance: [1, 2, 4, 5, 6, 7, 8, 9, 12]
