# The paper's compartment on a closed helicoid (Volina, Pylypaka et al. 2026, Table 1, row 1).
#
# The generatrix passes through the axis (r = 0 in eq. 1); inner_radius is the shaft. The
# particle starts at rest on the blade at the shaft, 0.03 m from the axis (u0 = 0.03 m).
# Same file for the node and the CLI:
#   ros2 run helicoid_sim sim_node --ros-args --params-file config/closed.yaml
#   helicoid-sim simulate --params-file config/closed.yaml --duration 1 --output traj.csv
# Units: SI (m, s, rad, kg), except helix_angle_deg.
helicoid_sim:
  ros__parameters:
    helicoid_type: closed
    inner_radius: 0.03     # shaft radius, m
    outer_radius: 0.1      # R, where the casing is, m
    helix_angle_deg: 15.0  # beta at R, deg: a pitch of 2 pi R tan(beta) = 0.168 m
    omega: 10.0            # blade speed, rad/s (clockwise seen from above: it lifts)
    friction: 0.3          # f, particle on blade
    mass: 1.0              # kg; scales the forces, not the motion
    gravity: 9.81          # m/s^2
    start_radius: 0.03     # m from the axis: at the shaft
    start_angle: 0.0       # alpha0, rad
    start_u_dot: 0.0       # at rest relative to the blade
    start_alpha_dot: 0.0
    casing: true           # a fixed cylinder at R: stage 2, on blade and casing at once
    casing_friction: -1.0  # f2, particle on casing; negative: equal to friction
    conveyor_height: 0.0   # m, absolute z of the discharge at the top; 0: no top
    end_time: 0.0          # s; 0: no end time (the CLI's --duration still bounds the run)
