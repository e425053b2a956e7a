"""barcontact.contact."""
