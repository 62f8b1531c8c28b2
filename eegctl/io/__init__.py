"""eegctl.io"""
