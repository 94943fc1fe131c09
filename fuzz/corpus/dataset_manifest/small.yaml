format: btfkit.dataset/1
rig: "none (render-only)"
camera: "simulated: coins:seed=1,size=256,count=14 size=8 spp=1 shadows=on"
seed: 1
image: {width: 8, height: 8, channels: 3}
summary: {captured: 6, missing: 0, excluded: 0}
sampling:
  name: "small"
  views:
    - {id: 0, theta: 0, phi: 0}
    - {id: 1, theta: 40, phi: 0}
    - {id: 2, theta: 40, phi: 180}
  lights:
    - {id: 0, theta: 30, phi: 0}
    - {id: 1, theta: 30, phi: 180}
entries:
  - {view: 0, light: 0, status: captured, view_requested: {theta: 0, phi: 0}, light_requested: {theta: 30, phi: 0}, view_achieved: {theta: 0, phi: 0}, light_achieved: {theta: 30, phi: 0}, file: "images/v000_l000.exr", checksum: "fnv1a64:0fa6b32a84836a71"}
  - {view: 0, light: 1, status: captured, view_requested: {theta: 0, phi: 0}, light_requested: {theta: 30, phi: 180}, view_achieved: {theta: 0, phi: 0}, light_achieved: {theta: 30, phi: 180}, file: "images/v000_l001.exr", checksum: "fnv1a64:253eef1dd7eb846c"}
  - {view: 1, light: 0, status: captured, view_requested: {theta: 40, phi: 0}, light_requested: {theta: 30, phi: 0}, view_achieved: {theta: 40, phi: 0}, light_achieved: {theta: 30, phi: 0}, file: "images/v001_l000.exr", checksum: "fnv1a64:f3810ee9be8e6bdc"}
  - {view: 1, light: 1, status: captured, view_requested: {theta: 40, phi: 0}, light_requested: {theta: 30, phi: 180}, view_achieved: {theta: 40, phi: 0}, light_achieved: {theta: 30, phi: 180}, file: "images/v001_l001.exr", checksum: "fnv1a64:4d353c37ed7b9371"}
  - {view: 2, light: 0, status: captured, view_requested: {theta: 40, phi: 180}, light_requested: {theta: 30, phi: 0}, view_achieved: {theta: 40, phi: 180}, light_achieved: {theta: 30, phi: 0}, file: "images/v002_l000.exr", checksum: "fnv1a64:55ca5658a9e286ab"}
  - {view: 2, light: 1, status: captured, view_requested: {theta: 40, phi: 180}, light_requested: {theta: 30, phi: 180}, view_achieved: {theta: 40, phi: 180}, light_achieved: {theta: 30, phi: 180}, file: "images/v002_l001.exr", checksum: "fnv1a64:5c05dcbaf4a3db92"}
