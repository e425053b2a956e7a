"""barcontact.apps."""
