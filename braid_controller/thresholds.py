"""Thresholds that several parts of a decision share, one name and one value
each (m, m/s).

A part that needs its own threshold of the same kind names it after what it
does (``pass_order.ORDER_CRAWL``), so that one word never has two values.
"""

#: Below this speed (m/s) a car counts as standing: it has not started, it
#: waits, it does not move in a situation (schedule, order of passage, the
#: historical stop line).
STANDING_SPEED = 0.5
#: Where a waiting car stops: this far (m) before the junction entry, or before
#: its band once in the box (order of passage, the historical stop line).
STOP_MARGIN = 1.0
