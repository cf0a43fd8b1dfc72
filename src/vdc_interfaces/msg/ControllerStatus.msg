# One control period: the common part every law has, then the law's own terms by name, so
# that a bag explains itself and a new law needs no message change.
std_msgs/Header header             # stamp: the sample time of the measurement used

string law                         # registry name of the law (vdc_controller.registry) [-]
string variant                     # the law's structure, e.g. "motion backlash inverse" [-]
uint64 tick                        # control period index since start [-]

# Input supervision (vdc_controller.supervisor). While the encoder or pressures are stale, or
# an input of the period was NaN/inf, the law is held and the valve gets 0 V.
uint16 FAULT_STALE_ENCODER = 1
uint16 FAULT_STALE_PRESSURES = 2
uint16 FAULT_NONFINITE_INPUT = 4
uint16 FAULT_ANGLE_RANGE = 8
uint16 FAULT_PRESSURE_RANGE = 16
uint16 faults                      # FAULT_* bits of this period [-]
bool law_held                      # the law did not run this period; command = 0 V [-]
uint64 rejected_inputs             # NaN/inf input messages rejected since start [-]
uint64 stale_events                # transitions into the stale state since start [-]

# Tracking.
float64 reference_angle            # theta_d [rad]
float64 measured_angle             # theta [rad]
float64 error                      # theta_d - theta [rad]
float64 velocity_estimate          # the law's theta_dot estimate (Harrison-Stoten, 4.1) [rad/s]

# Command.
float64 command_before_inverse     # u_d, before the backlash inverse (= command without one) [V]
float64 command                    # v, sent to the valve [V]
bool saturated                     # command clamped at the valve limit [-]

# The law's own terms (vdc_controller.law.TermSpec): the same names and units in every
# message of a run; NaN for a term the law did not compute this period.
string[] term_names                # e.g. required_torque, p_term, theta_b_1 [-]
string[] term_units                # SI unit of each term, e.g. "N m" [-]
float64[] term_values              # value of each term [term_units]

# Loop timing (wall clock in real time; the nominal period and 0 in lock-step).
float64 period                     # time since the previous measurement was handled [s]
float64 jitter                     # period - nominal control period [s]
float64 latency                    # measurement received -> command published [s]
