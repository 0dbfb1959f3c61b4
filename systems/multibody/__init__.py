"""The robot's multibody models in plain numerics: the legs' and the arm's serial-chain kinematics, the
legs' rows of the inverse dynamics, the Operational Space Formulation (eqs. 5-10) and linear algebra over AutoDiffXd. Pure
models, no LeafSystem; they import only `locosoil.models`."""
