type: vgroove
slope_deg: 45
period: 16
