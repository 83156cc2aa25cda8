"""What a person reads: text tables and PNG figures, drawn from computed numbers."""
