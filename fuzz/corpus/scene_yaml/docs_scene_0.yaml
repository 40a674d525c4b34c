objects:
  - {name: target1, shape: cylinder, size_mm: [28, 2], position_mm: [-150, 100, 250],
     axis: camera, material: retroreflective, reflectivity: 3}
