# State of the hardware bridge (vdc_hardware_bridge): lifecycle, fail-safes, link counters.
std_msgs/Header header             # stamp: when the status was taken

uint8 FAULT_SUPPLY_OVERPRESSURE = 1
uint8 FAULT_ANGLE_LIMIT = 2

bool output_enabled                # lifecycle active: commands may reach the valve [-]
uint8 faults                       # latched FAULT_* bits; cleared only by ~/clear_fault [-]
bool deadman                       # no valid command within safety.command_timeout [-]
float64 command_age                # age of the last valid command (inf if none) [s]
float64 sent_voltage               # last voltage sent to the target [V]
float64 applied_voltage            # what the target reports its DAC applies [V]
bool target_deadman                # the target's own dead-man holds 0 V [-]

uint32 target_session              # session id of the target being followed [-]
uint64 target_restarts             # session changes seen (target restarted) [-]
uint64 samples_accepted            # SAMPLE datagrams applied [-]
uint64 malformed                   # datagrams dropped: size, magic, version, kind, CRC [-]
uint64 duplicated                  # datagrams dropped: sequence number seen before [-]
uint64 reordered                   # datagrams dropped: older than one already applied [-]
uint64 late                        # datagrams dropped: one-way delay over safety limit [-]
uint64 lost                        # sequence numbers never received [-]
uint64 commands_sent               # COMMAND datagrams sent [-]
uint64 commands_rejected           # NaN/inf/out-of-range valve commands rejected [-]
uint64 deadman_events              # transitions into the dead-man state [-]
float64 link_delay                 # one-way delay of the last sample beyond the best seen [s]
