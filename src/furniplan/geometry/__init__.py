"""Parts (each mesh in its own body frame), poses, contacts, collision."""
