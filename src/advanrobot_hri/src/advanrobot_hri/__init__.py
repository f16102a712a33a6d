"""The web human-robot interface and its server (thesis section 4.4)."""
