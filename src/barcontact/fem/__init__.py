"""barcontact.fem."""
