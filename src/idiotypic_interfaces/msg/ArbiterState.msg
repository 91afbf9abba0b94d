# The idiotypic network's state after one arbitration (eqs. 3-15 of Whitbrook et al. 2007).
# Arrays are indexed by antibody id (config/antibodies.yaml).

uint8 NUM_ANTIBODIES=16

std_msgs/Header header
string system              # S1, S2 or S3
uint8 dominant             # dominant antigen this period
uint8 stage1_winner        # w1 = argmax T1 (the antigenic winner)
uint8 winner               # the antibody selected to act
float64[16] t1             # antigen stimulation T1
float64[16] t2             # idiotypic suppression T2
float64[16] t3             # idiotypic stimulation T3
float64[16] tg             # total strength Tg = T1 - k1 T2 + T3
float64[16] concentrations # C after this period's update (all 1 for S1 and S2)
float64[16] activations    # A = C Tg (S3)
float64 reward             # r_f given to the previous period's action
bool penalised             # r_f < 0 (the winner's concentration was restored)
uint32 period              # arbitration period index
