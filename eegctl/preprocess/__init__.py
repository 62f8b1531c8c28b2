"""eegctl.preprocess"""
