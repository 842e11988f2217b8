"""Parts, poses, contacts and collision."""
