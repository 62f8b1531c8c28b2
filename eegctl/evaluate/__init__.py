"""eegctl.evaluate"""
