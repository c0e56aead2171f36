# mppi_controller with the paper's field setup (Genua et al., Sec. IV-B), unchanged: K = 1000 rollouts,
# H = 40 steps of 0.1 s, sigma_v 0.2 m/s, sigma_w 0.1 rad/s, temperature 0.4, lambda_term 12, lambda_hdg 0.5.
# With the global route leading it, these values pass every controller test (round a post, through a
# gap in a wall, round a risk-80 patch, across a risk-80 band, stop at a gap narrower than the chair), so
# config/mppi_controller.yaml keeps them as our defaults too.
mppi_controller:
  ros__parameters:
    samples: 1000
    horizon: 40
    dt: 0.1
    sigma_v: 0.2
    sigma_w: 0.1
    temperature: 0.4
    risk.weight: 1.0
    terminal.weight: 12.0
    heading.weight: 0.5
