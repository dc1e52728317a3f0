"""The one exception the exporter raises for a model it cannot take."""


class ModelError(Exception):
    """A model the exporter cannot export; the message names the cause and the place
    (file:line of the Modelica source, the variables and equations involved)."""
