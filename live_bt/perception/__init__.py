"""LIVE perception on one robot: LTF / STF / DF classification and the inspection-region tracker."""
