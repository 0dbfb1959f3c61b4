"""The robot's multibody models in plain numerics: the legs' serial-chain kinematics and their rows of
the inverse dynamics, the Operational Space Formulation (eqs. 5-10) and linear algebra over AutoDiffXd. Pure
models, no LeafSystem; they import only `locosoil.models`."""
