# The idiotypic network's state after one arbitration or learning point (eqs. 3-15 of
# Whitbrook et al. 2007). Arrays are indexed by antibody id (config/antibodies.yaml).
# phase ARBITRATE: a selection was made and `linear`/`angular` commanded (lockstep runs take
# the command from here); phase LEARN: the selection of `period` was scored (`reward`).

uint8 NUM_ANTIBODIES=16
uint8 PHASE_ARBITRATE=0    # same values as Antigens.PHASE_*
uint8 PHASE_LEARN=1

std_msgs/Header header
string system              # S1, S2 or S3
bool weak                  # weak learning scheme
float64 k1                 # network parameters in use
float64 b
float64 k2
bool[8] presenting         # antigens presenting at the arbitration point
uint8 dominant             # dominant antigen this period
uint8 stage1_winner        # w1 = argmax T1 (the antigenic winner)
uint8 winner               # the antibody selected to act
float64[16] t1             # antigen stimulation T1
float64[16] t2             # idiotypic suppression T2
float64[16] t3             # idiotypic stimulation T3
float64[16] tg             # total strength Tg = T1 - k1 T2 + T3
float64[16] concentrations # C after this period's update (all 1 for S1 and S2)
float64[16] activations    # A = C Tg (S3)
float64[128] paratope      # P after this point, row-major (16 antibodies x 8 antigens)
string idiotope_mode       # fixed (Table IV) or variable (random start developed by negative scores, paper VII-B)
float64[128] idiotope      # I after this point, row-major like paratope (changes only when variable); since 0.2.0
float64 reward             # LEARN: r_f given to this period's action; ARBITRATE: the previous one's (NaN if none)
bool penalised             # r_f < 0 (the winner's concentration was restored)
uint32 period              # arbitration period index
uint8 phase                # PHASE_ARBITRATE or PHASE_LEARN
float64 linear             # command issued this period, m/s (base_link)
float64 angular            # rad/s, counter-clockwise positive
string arbiter_id          # the publishing arbiter's identity (node name and a token per process): a lockstep sim accepts states from one arbiter only
