views:
  - {theta_deg: 0, count: 1}
  - {theta_deg: 15, count: 6}
  - {theta_deg: 30, count: 6, phi_offset_deg: 30}
lights:
  - {theta_deg: 25, count: 4, phi_offset_deg: 45}
  - {theta_deg: 75, count: 8, phi_offset_deg: 22.5}
