# Reference profile: trajectory_gen. SI units (angles in rad). Every value names its source.
# mode and control_period come from common.yaml (passed first to every node).
trajectory_gen:
  ros__parameters:
    profile: sine                   # thesis (4.9)
    lookahead: 1                    # [ticks] estimate: one tick ahead saves the controller a DDS hop (bench_lockstep)
    duration: 0.0                   # [s] design: the plant's duration, so no reference follows the last tick; 0 = unbounded
    check_horizon: 300.0            # [s] estimate: start-up limit scan of an unbounded run, 5 sine periods of (4.9) and the chirp's sweep
    required_subscribers: ['reference=1']  # [topic=count] design: the controller's subscription; vdc_bringup.graph gives the list
    limits:
      angle_min: -0.52359878        # [rad] estimate: soft limit -30 deg, as controller.yaml supervisor.angle_min
      angle_max: 1.04719755         # [rad] estimate: soft limit 60 deg, as controller.yaml supervisor.angle_max
      velocity_max: 1.0             # [rad/s] estimate: 5.7x the thesis sine's peak (4.9), 2.3x the default chirp's
      acceleration_max: 10.0        # [rad/s^2] estimate: 57x the sine's peak, 1.8x the default chirp's (2 deg at 2 Hz)
    sine:
      amplitude: 0.17453293         # [rad] thesis (4.9): 10 deg
      bias: 0.20943951              # [rad] thesis (4.9): 12 deg
      frequency: 1.0                # [rad/s] thesis (4.9): sin(1 t)
      phase: 0.0                    # [rad] thesis (4.9)
    step:
      initial: 0.20943951           # [rad] estimate: the sine's bias
      final: 0.29670597             # [rad] estimate: +5 deg step
      t_step: 1.0                   # [s] estimate
    smooth_step:
      initial: 0.20943951           # [rad] estimate: the sine's bias
      final: 0.29670597             # [rad] estimate: +5 deg
      t_start: 1.0                  # [s] estimate
      duration: 2.0                 # [s] estimate
    chirp:
      amplitude: 0.034906585        # [rad] estimate: 2 deg keeps the peak speed near the sine's
      bias: 0.20943951              # [rad] estimate: the sine's bias
      f0: 0.1                       # [Hz] estimate
      f1: 2.0                       # [Hz] estimate: below the 4.5 Hz hydraulic resonance
      sweep_time: 60.0              # [s] estimate
    multisine:                      # the thesis sine (4.9) plus a 1 deg, 1 Hz excitation, which separates J from mgl (vdc_controller/identification.py)
      amplitudes: [0.17453293, 0.017453293]  # [rad] thesis (4.9): 10 deg; estimate: 1 deg of excitation, 0.11 rad/s and 0.69 rad/s^2 on top of the sine
      frequencies: [0.15915494, 1.0]  # [Hz] thesis (4.9): 1 rad/s; estimate: 1 Hz, where J w^2 / mgl = 4, against 0.1 at the sine's 1 rad/s
      phases: [0.0, 0.0]            # [rad] estimate: both start at the bias (moving, 0.28 rad/s, as the thesis sine does)
      bias: 0.20943951              # [rad] thesis (4.9): 12 deg
