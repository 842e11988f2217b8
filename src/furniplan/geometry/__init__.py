"""Parts, poses, contacts, collision, and rotating an assembly onto another resting pose."""
