"""dpcrane."""
