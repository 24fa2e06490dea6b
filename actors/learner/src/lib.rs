//! Learners: the S1 coin Q-learner (and, later, the S0 graspability learner).
