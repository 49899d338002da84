format: fuzzycloth/scene
version: 1
name: tiny
cloth: {grid: [3, 3], spacing: 1.0, mass: 0.3, axis_i: [0, 0, 1], axis_j: [1, 0, 0]}
springs: {structural: {stiffness: 180}, shear: {stiffness: 180}}
forces: {gravity: [0, -9.81, 0], damping: 3.0}
pins: [{corner: top_left}, {corner: top_right}]
stepper: {method: symplectic_euler, dt: 0.01, duration: 0.2}
reference: {method: DOP853, rtol: 1.0e-9, atol: 1.0e-11}
