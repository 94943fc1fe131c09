name: small
views: [{theta_deg: 0, count: 1}, {theta_deg: 40, count: 2}]
lights: [{theta_deg: 30, count: 2}]
