name: consumer-small
views:  [{theta_deg: 0, count: 1}, {theta_deg: 30, count: 6}, {theta_deg: 60, count: 6}]
lights: [{theta_deg: 0, count: 1}, {theta_deg: 45, count: 6}]
