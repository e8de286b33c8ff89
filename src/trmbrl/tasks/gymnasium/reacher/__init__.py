"""``Reacher-v5`` learnt from scratch: the model learns the arm, the objective reads the target."""
