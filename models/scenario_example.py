"""Example scenario file for ``vbi-exudyn run``: three cars at 250 km/h over the Table 1 bridge
on a 2500 m curve with balanced cant."""

from vbi_exudyn import Scenario, Train, default_car3d, kmh, table1_bridge

SCENARIO = Scenario(bridge=table1_bridge(radius=2500.0, cant="balanced"),
                    train=Train.uniform(default_car3d(), 3), speed=kmh(250), tail=0.2,
                    name="three cars, R = 2500 m, balanced cant, 250 km/h")
