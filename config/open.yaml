# The paper's compartment on an open helicoid (Table 1, row 2, printed there as "closed").
#
# A hole of radius r = inner_radius = 0.03 m around the axis; the blade's inner edge is u = 0.
# The particle starts at rest on that edge (u0 = 0, 0.03 m from the axis), as in the paper.
# There the blade is vertical (its tangent plane holds the axis direction), so the normal
# force needed is N = -m r omega^2 = -3 N: the particle leaves the blade at t = 0, flies,
# lands and slides (see docs/model.md §5; the paper integrates through it as if the blade pulled).
# Units: SI (m, s, rad, kg), except helix_angle_deg.
helicoid_sim:
  ros__parameters:
    helicoid_type: open
    inner_radius: 0.03     # hole radius r, m; same compartment as closed.yaml
    outer_radius: 0.1      # R, where the casing is, m
    helix_angle_deg: 15.0  # beta at R, deg
    omega: 10.0            # blade speed, rad/s
    friction: 0.3          # f, particle on blade
    mass: 1.0              # kg
    gravity: 9.81          # m/s^2
    start_radius: 0.03     # m from the axis: the hole's edge, u0 = 0
    start_angle: 0.0       # alpha0, rad
    start_u_dot: 0.0       # at rest relative to the blade
    start_alpha_dot: 0.0
    casing: true           # a fixed cylinder at R: stage 2, on blade and casing at once
    casing_friction: -1.0  # f2, particle on casing; negative: equal to friction
    conveyor_height: 0.0   # m, absolute z of the discharge at the top; 0: no top
    end_time: 0.0          # s; 0: no end time
