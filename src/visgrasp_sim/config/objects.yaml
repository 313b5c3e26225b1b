# visgrasp_sim object catalogue. Sizes in metres, mass in kg, friction = Bullet lateral friction
# coefficient of the object (Bullet multiplies it with the finger's 1.0), texture = procedural
# pattern (see visgrasp_sim/textures.py), colours RGB 0-255.
# Soft objects: material Young's modulus [Pa] and Poisson ratio are real-world-like values; they
# are mapped to Bullet NeoHookean Mu/Lambda by visgrasp_sim.catalogue.neohookean_parameters
# (documented there, parameters in the `soft_material_mapping` block below).
# damage_squeeze (soft): the squeeze, as a fraction of the rest extent across the fingers, at which
# the object counts as crushed (ground truth `damaged`, latched until reset). Bullet's FEM does not
# burst or squeeze out between flat pads: squeezed harder, the pads sink into the mesh instead, so
# the upper edge of the squeeze window is this limit (a modelling choice, not a measured value).
soft_material_mapping:
  reference_youngs_modulus: 50000.0   # [Pa] maps to reference_mu
  reference_mu: 2000.0                # Bullet Mu that was measured stable at 1/480 s, ~100 nodes
  exponent: 0.5                       # Mu = reference_mu * (E / reference_E) ** exponent
  mu_range: [600.0, 4500.0]  # stable up to 4500 at 1/480 s (6000 blew up the roll); 600 sags
  max_poisson_ratio: 0.4              # Lambda = Mu * 2 nu / (1 - 2 nu) grows without bound at 0.5
  damping: 0.05

objects:
  bottle:
    description: hard plastic bottle
    kind: rigid
    shape: bottle            # cylinder body + neck (visual), collision cylinder
    radius: 0.03
    height: 0.14
    mass: 0.3
    friction: 0.5
    texture: {pattern: label, base: [200, 225, 240], ink: [20, 60, 160], seed: 11}
  can:
    description: aluminium drink can
    kind: rigid
    shape: cylinder
    radius: 0.033
    height: 0.115
    mass: 0.35
    friction: 0.4
    texture: {pattern: label, base: [190, 20, 30], ink: [245, 245, 245], seed: 12}
  lettuce:
    description: lettuce-like leafy head
    kind: soft
    shape: ellipsoid
    semi_axes: [0.034, 0.034, 0.03]
    cells: 4                 # tet grid cells per axis (x, y even: mirror-symmetric); 125 nodes
    mass: 0.12
    friction: 1.2
    youngs_modulus: 80000.0
    poisson_ratio: 0.3
    damage_squeeze: 0.4
    texture: {pattern: leaves, base: [70, 150, 50], ink: [190, 235, 140], seed: 21}
  mozzarella:
    description: slippery mozzarella ball
    kind: soft
    shape: ellipsoid
    semi_axes: [0.03, 0.03, 0.027]
    cells: 4
    mass: 0.1
    friction: 1.0
    youngs_modulus: 50000.0
    poisson_ratio: 0.33
    damage_squeeze: 0.4
    texture: {pattern: speckle, base: [245, 242, 230], ink: [150, 145, 120], seed: 22}
  croissant:
    description: croissant
    kind: soft
    shape: croissant
    length: 0.10
    width: 0.05
    height: 0.035
    bend: 0.5
    cells: 3
    mass: 0.06
    friction: 1.2
    youngs_modulus: 30000.0
    poisson_ratio: 0.25
    damage_squeeze: 0.5
    texture: {pattern: stripes, base: [200, 140, 60], ink: [120, 70, 25], seed: 23}
  paper_towel_roll:
    description: paper towel roll (hollow)
    kind: soft
    shape: tube
    outer_radius: 0.034
    inner_radius: 0.018
    height: 0.09
    n_theta: 12
    n_radial: 2
    n_z: 3
    mass: 0.08
    friction: 1.2
    youngs_modulus: 120000.0
    poisson_ratio: 0.2
    damage_squeeze: 0.4
    texture: {pattern: flowers, base: [250, 250, 250], ink: [60, 110, 200], seed: 24}
