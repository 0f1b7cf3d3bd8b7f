"""Any serial chain from its URDF: link capsules fitted to the collision primitives
(:mod:`~fenceless.cell.robot.chain.capsules`), the hazard envelope
(:mod:`~fenceless.cell.robot.chain.envelope`), inverse kinematics by bounded least squares
(:mod:`~fenceless.cell.robot.chain.ik`), the SCARA's fast paths
(:mod:`~fenceless.cell.robot.chain.scara`) and the capsules' floor shadow
(:mod:`~fenceless.cell.robot.chain.shadow`). No public names of its own: import from the modules.
"""
