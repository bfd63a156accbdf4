"""Bucket-elevator toolkit: design numbers by the standard methods, kinematics, studies."""
