# The antigens presenting at one control tick, and the sensor summary they were derived
# from (the summary is what the arbiter's reinforcement learning scores an action by).

uint8 PHASE_ARBITRATE=0   # an arbitration point: select a new antibody
uint8 PHASE_LEARN=1       # a learning point: score the antibody acting since the last arbitration
uint8 PHASE_CONTROL=2     # an ordinary control tick

uint8 NUM_ANTIGENS=8

std_msgs/Header header
bool[8] presenting        # index = antigen id (config/antigens.yaml)
uint8 dominant            # the presenting antigen of highest priority

# Sensor summary (metres; sectors 0 = leftmost .. 7 = rightmost of the front laser).
# float64, so the arbiter scores exactly the values the headless loop computes.
float64 min_range         # minimum laser reading
uint8 min_sector          # sector of the minimum reading
uint8 max_sector          # sector with the maximum mean reading
float64 average           # mean laser reading
float64 rear_mean         # mean of the 8 rear sonar ranges
bool stalled              # the simulator's stall flag
bool marker_visible       # a marker-coloured blob is in view; `marker` is valid only then
Blob marker               # the largest marker-coloured blob
uint32 image_width        # blob image size, pixels
uint32 image_height

# Odometry pose in the odom frame (learning scores distance travelled).
float64 x                 # m
float64 y                 # m
float64 yaw               # rad, counter-clockwise from +x

uint32 period             # arbitration period index (0 = the first)
uint8 phase               # PHASE_ARBITRATE, PHASE_LEARN or PHASE_CONTROL
