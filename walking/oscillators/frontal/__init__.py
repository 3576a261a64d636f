"""The frontal biped with impacts (chapters 3.3 and 4): intuitive and optimal laws."""
