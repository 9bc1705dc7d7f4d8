# The disk limit: a closed helicoid with helix angle 0 and no shaft is a horizontal disk.
#
# With beta = 0 and r = 0 the equations of motion reduce to the paper's eq. (16) (polar
# coordinates on a turning disk) and N = m g. A particle at rest 0.03 m from the axis of a disk
# turning at 10 rad/s slides outward, since omega^2 rho = 3.0 m/s^2 exceeds f g = 2.94 m/s^2,
# reaches the rim at R and slides round it (stage 2: on a flat blade there is no lift).
# Units: SI (m, s, rad, kg), except helix_angle_deg.
helicoid_sim:
  ros__parameters:
    helicoid_type: closed
    inner_radius: 0.0      # no shaft: the disk reaches the axis
    outer_radius: 0.1      # rim of the disk, m
    helix_angle_deg: 0.0   # flat
    omega: 10.0            # rad/s
    friction: 0.3
    mass: 1.0              # kg
    gravity: 9.81          # m/s^2
    start_radius: 0.03     # m from the axis
    start_angle: 0.0       # rad
    start_u_dot: 0.0       # at rest relative to the disk
    start_alpha_dot: 0.0
    casing: true           # a fixed cylinder at R: stage 2, on blade and casing at once
    casing_friction: -1.0  # f2, particle on casing; negative: equal to friction
    conveyor_height: 0.0   # m, absolute z of the discharge at the top; 0: no top
    end_time: 0.0          # s; 0: no end time
