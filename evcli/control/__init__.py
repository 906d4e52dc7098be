"""Driver models: they turn the speed error into one pedal command in [-1, 1]."""
