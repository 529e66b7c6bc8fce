# Parameters of the berthing planner nodes (ros2 run ... --ros-args --params-file planner.yaml)
berth_planner:
  ros__parameters:
    autostart: true           # configure + activate by itself (managed node); false: wait
                              # for lifecycle transitions on berth_planner/change_state
    ship: "A"
    port: ""                  # port GeoJSON (docs/port_format.md); "" = the built-in pond
    berth: ""                 # the port's berth to go to; "" = its only berth
    n_segments: 30
    saturation_profile: ""      # "paper" (artificial saturation), "full" (hardware); "" = default
    horizon: 0.0              # s, longest plan; 0 = 2.5 s x n_segments x 4, stretched
    max_solve_time: 60.0      # s, bound of a plan while the ship waits for its first one
    replan_solve_time: 15.0   # s, bound of every plan while the ship is under way
    replan_iterations: 60     # iterations per solve of such a replan; 0 = no bound
    recomputations: "relaxed_then_full,stretched_corridor,other_n"   # tried in turn by the
                              # retries while the cold plan of a ship with no plan fails
    replan_period: 0.0        # s; 0 = plan only when `replan` is called
    map_frame: "map"
    stale_odom_timeout: 2.0   # s (node clock) after which odometry counts as stale
    lead_time: -1.0           # s a plan starts after its odometry; < 0: 1.3 x recent solves
    first_lead_time: -1.0     # s, lead of the first plan when lead_time < 0; < 0: automatic
    ship_tracks_plans: true   # the plan_tracker keeps the ship on its plans (docs/tracking.md)
    signing_key: ""           # Ed25519 private key PEM; "" = plans go out unsigned

plan_tracker:
  ros__parameters:
    ship: "A"
    saturation_profile: ""      # the planner's saturation_profile (rudder angles clipped to it)
    map_frame: "map"
    law_step: 0.0             # s between the tracking law's gains; 0 = 0.5 s x sqrt(scale)
    trusted_keys: ""          # PEM file of the public keys whose signed plans are tracked
    observer: true            # commands from the odometry filtered on the ship model

mock_ship:
  ros__parameters:
    ship: "A"
    initial_state: [14.0, 0.2, -2.0, 0.0, 3.14159, 0.0]   # lab order x, u, y, v, psi, r (MMG)
    wind_speed: 0.0           # m/s
    wind_direction: 0.0       # rad, where the wind comes FROM, clockwise from x0 (paper)
    rate: 10.0                # Hz of odom and wind
    time_scale: 1.0           # sim seconds per wall second
    model_mismatch: 1.0       # scales the hull coefficients when != 1
    wait_for_plan: true       # hold the initial state and clock until the first plan
    noise: [0.0, 0.0, 0.0, 0.0]   # odometry 1-sigma: position m, heading rad, speed m/s, yaw rate rad/s
    noise_seed: 0
    map_frame: "map"
    base_frame: "base_link"
    trusted_keys: ""          # PEM file of the public keys whose signed plans steer; "" = any plan
    command_timeout: 1.0      # s (sim) the tracker's actuator_commands count; 0 = open loop
