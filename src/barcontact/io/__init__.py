"""barcontact.io."""
