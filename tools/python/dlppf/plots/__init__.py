"""Figures of dlppf's reports (matplotlib): the distance sweep's Figure 20 and working-distance curve."""
