"""The double pendulum (chapter 3.2): speed-gradient and adjusted-angle energy laws."""
