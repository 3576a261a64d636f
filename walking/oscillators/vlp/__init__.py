"""The variable-length pendulum (chapter 2): relay laws (2.39) and energy feedback."""
