"""A point light that rides on a frame and point, as PyDy's ``PointLight``.

::

    PointLight([name,] frame, point | particle, color='white')
    PointLight([name,] rigid_body, color='white')

Give lights to the scene, ``Scene(N, O, *frames, lights=[light])``: they then
light it instead of the page's default lamp (a soft sky light stays, so that
faces turned away are not black). Its brightness does not fall off with
distance.

Examples
--------
>>> import sympy.physics.mechanics as me
>>> N, O = me.ReferenceFrame('N'), me.Point('O')
>>> light = PointLight('lamp', N, O.locatenew('L', 10 * N.z), color='lightyellow')
>>> light.color, str(light), repr(light)
('lightyellow', 'PointLight: lamp', 'PointLight')
"""

from __future__ import annotations

from .camera import _Placed
from .checked import Checked
from .shapes import ShapeError, css_color

__all__ = ["PointLight"]


class PointLight(_Placed):
    """A point light on a frame and point (PyDy's signature).

    Parameters
    ----------
    *args : name, frame, point
        ``([name,] frame, point | particle)`` or ``([name,] rigid_body)``:
        the name (str, default ``'unnamed'``), then a ReferenceFrame and a
        Point (or Particle), or a RigidBody (its frame and mass centre).
        Where it is.
    color : str, default 'white'
        A CSS colour name or hex string; :attr:`color` returns it as given.
    **kwargs
        Other settable attributes by keyword (``name='lamp'``).

    Raises
    ------
    TypeError, ValueError
        For a colour that is not a str, or one the page does not know (as PyDy).
    VisualizationError
        For arguments in none of the forms.

    Examples
    --------
    >>> import sympy.physics.mechanics as me
    >>> N, O = me.ReferenceFrame('N'), me.Point('O')
    >>> PointLight('lamp', N, O.locatenew('L', 5 * N.y), color='orange').spec()
    {'name': 'lamp', 'color': '#ffa500'}
    """

    def __init__(self, *args, color: str = "white", **kwargs):
        self.color = color
        super().__init__(*args, **kwargs)

    color = Checked(lambda light, value: _light_color(value),
                    "The colour as given (a CSS name or hex string).")

    def spec(self) -> dict:
        """What the page needs besides the transform.

        Returns
        -------
        dict
            ``name`` and ``color`` (as hex).

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> PointLight('lamp', N, O).spec()
        {'name': 'lamp', 'color': '#ffffff'}
        """
        return {"name": self.name, "color": css_color(self.color)}

    def generate_scene_dict(self) -> dict:
        """``{id(self): ...}``: PyDy's description of the light at the first time evaluated.

        Returns
        -------
        dict
            ``{id(self): description}``: name, type, colour, ``init_orientation``.

        Raises
        ------
        RuntimeError
            Before :meth:`evaluate_transformation_matrix`.

        Examples
        --------
        >>> import sympy.physics.mechanics as me
        >>> N, O = me.ReferenceFrame('N'), me.Point('O')
        >>> lamp = PointLight('lamp', N, O)
        >>> _ = lamp.generate_transformation_matrix(N, O)
        >>> _ = lamp.generate_numeric_transform_function([], [])
        >>> _ = lamp.evaluate_transformation_matrix([], [])
        >>> lamp.generate_scene_dict()[id(lamp)]['color']
        'white'
        """
        return {id(self): {"name": self.name, "type": type(self).__name__, "color": self.color,
                           "simulation_id": id(self),
                           "init_orientation": self._evaluated()[0]}}


def _light_color(value: str) -> str:
    """``value`` if it is a colour the page knows (a TypeError or ValueError, as PyDy's, if not)."""
    if not isinstance(value, str):
        raise TypeError(f"color must be a str (a CSS colour name or hex string), "
                        f"not {value!r}")
    try:
        css_color(value)
    except ShapeError as error:
        raise ValueError(str(error)) from None
    return value
