"""Control laws, one per module, each implementing :class:`controller.law.ControlLaw`."""
