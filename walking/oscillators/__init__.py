"""Energy control of oscillations, chapters 2-4 of the thesis: the variable-length pendulum
(:mod:`.vlp`), the double pendulum (:mod:`.double_pendulum`) and the frontal plane's
rocking (:mod:`.frontal`), their scenarios (:mod:`.scenarios`, run by name through
:mod:`.registry`: ``rotto simulate``) and the thesis's numbers beside a scenario's
(:mod:`.comparison`: ``rotto simulate --compare``)."""
