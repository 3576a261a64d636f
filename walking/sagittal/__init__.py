"""Sagittal walking of the five-mass biped (thesis section 5.3): the step's virtual
constraint from a ballistic motion (:mod:`.constraint`), the position loops, knee function
and energy laws (:mod:`.controller`), and the walk itself with its measures (:mod:`.walk`)."""
