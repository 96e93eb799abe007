"""Robot hands: the registry of hand descriptions, procedurally built hands and retargeting onto them."""
