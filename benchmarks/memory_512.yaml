# A 512 x 512 cloth hung from 64 pins (every 8th node of row 0), symplectic Euler, no reference:
# the memory check of issue 7. Peak RSS must not grow with the run's length:
#   /usr/bin/time -v fuzzycloth run benchmarks/memory_512.yaml -o /tmp/m --quiet --set stepper.steps=N
format: fuzzycloth/scene
version: 1
name: big512
cloth: {grid: [512, 512], spacing: 0.01, mass: 0.001, axis_i: [0, -1, 0], axis_j: [1, 0, 0]}
springs:
  structural: {stiffness: 1000}
  shear: {stiffness: 1000}
  bend: {stiffness: 1000}
forces: {gravity: [0, -9.81, 0], damping: 0.002}
pins: [{node: [0, 0]}, {node: [0, 8]}, {node: [0, 16]}, {node: [0, 24]}, {node: [0, 32]}, {node: [0, 40]}, {node: [0, 48]}, {node: [0, 56]}, {node: [0, 64]}, {node: [0, 72]}, {node: [0, 80]}, {node: [0, 88]}, {node: [0, 96]}, {node: [0, 104]}, {node: [0, 112]}, {node: [0, 120]}, {node: [0, 128]}, {node: [0, 136]}, {node: [0, 144]}, {node: [0, 152]}, {node: [0, 160]}, {node: [0, 168]}, {node: [0, 176]}, {node: [0, 184]}, {node: [0, 192]}, {node: [0, 200]}, {node: [0, 208]}, {node: [0, 216]}, {node: [0, 224]}, {node: [0, 232]}, {node: [0, 240]}, {node: [0, 248]}, {node: [0, 256]}, {node: [0, 264]}, {node: [0, 272]}, {node: [0, 280]}, {node: [0, 288]}, {node: [0, 296]}, {node: [0, 304]}, {node: [0, 312]}, {node: [0, 320]}, {node: [0, 328]}, {node: [0, 336]}, {node: [0, 344]}, {node: [0, 352]}, {node: [0, 360]}, {node: [0, 368]}, {node: [0, 376]}, {node: [0, 384]}, {node: [0, 392]}, {node: [0, 400]}, {node: [0, 408]}, {node: [0, 416]}, {node: [0, 424]}, {node: [0, 432]}, {node: [0, 440]}, {node: [0, 448]}, {node: [0, 456]}, {node: [0, 464]}, {node: [0, 472]}, {node: [0, 480]}, {node: [0, 488]}, {node: [0, 496]}, {node: [0, 504]}]
stepper: {method: symplectic_euler, dt: 0.0002, steps: 1000, max_strain: 5}
probes: {nodes: [[256, 256], [511, 511]], quantities: [position, velocity]}
reference: {method: none}
outputs: {plots: [], cloth_times: [0.05, 0.2]}
